"""One evidence row given as domain indices, answered by a fixed, short list of numpy calls.

:func:`compile_row` turns a bound ``answer`` plan into a :class:`RowProgram`,
once, when the question is compiled. Per call there is no dict and no step
object: each slice table is read by basic indexing (one int per Known
variable), a group of slices by one ``take`` on its flattened table and one
reduction; in linear space the steps left after binding are fused into
products of tables while they span few entries (:data:`FUSE_WORK`, or
:data:`SMALL_FUSE_WORK` for a plan too cheap for its order to matter); a product
is then one ``einsum`` when it is small (:data:`PAIRWISE_FROM`: a small
network's whole answer is one ``einsum``), else its private variables are
summed out first and its tables contracted two at a time, the smallest result
first, an order chosen for the row rather than taken from the plan's steps (a
large pair that sums is one ``np.matmul``, :class:`MatrixProduct`).
Log-space plans run their bound steps (log-sum-exp per eliminated variable) on
the gathered slices.

The result is the same as :func:`bprog.engine.execute.run_one`'s (up to the
order of floating-point sums); ``tests/test_engine_rows.py`` checks it on
random programs against the oracle and against the step-by-step executor.

The two sizes were set on the bench's questions, cycled as ``bench/peers.py``
asks them (200 per network, medians): with 2**11 and no pairs, water's
untabulated question took 53 us; with 2**15 and pairs, 43-45; pathfinder's
needed the private sums (24 us without, 14 with). Fusing wide costs compile
time (alarm's median row program 35 -> 47 us to compile, insurance's 78 ->
144), which the cheap plans (alarm's median cost is 921) never win back: plans under 2**12
additions keep 2**11.
"""

from __future__ import annotations

import heapq
import math
import string
from dataclasses import dataclass, field, replace
from operator import itemgetter
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .bind import Bound, Gather
from .einsum import einsum as _einsum
from .steps import execute_step

FUSE_WORK = 1 << 15  # entries x operands one fused expression may span (its einsums then go in pairs, see _Fuser)
SMALL_FUSE_WORK = 1 << 11  # the same for a plan of under REORDER_FROM additions: little to reorder, quick to compile
REORDER_FROM = 1 << 12  # plan cost (additions a row) from which fusing wide pays for the compile time it takes
MAX_OPERANDS = 32  # operands of one einsum call
PAIRWISE_FROM = 256  # entries of an einsum over three operands or more above which it is done in pairs
MATMUL_FROM = 1 << 11  # entries (of the two tables' variables) from which a pair that sums is one np.matmul
_LETTERS = string.ascii_letters
Leaf = tuple[int, tuple[str, ...]]  # a table in a slot, over its variables (a factor of an expression)
_add, _multiply, _matmul = np.add.reduce, np.multiply.reduce, np.matmul


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity (and no __eq__ to build at import)
class RowGather:
    """A slice table read for one row: ``table[index[p] for p in positions]``, or a group in one take."""

    slot: int
    table: np.ndarray  # plain: (Known..., free...); grouped: (members * card, free...)
    positions: tuple[int, ...]  # where its Known variables are in the question's evidence order
    offsets: np.ndarray | None  # grouped: member * card, added to the members' indices
    in_order: bool = False  # grouped, over every Known variable in the evidence order: the indices as given

    key: Callable[[Sequence[int]], Any] = field(init=False, repr=False, compare=False)  # index -> its positions

    def __post_init__(self) -> None:
        object.__setattr__(self, "key", _picker(self.positions))

    def read(self, index: Sequence[int], log: bool) -> np.ndarray:
        if self.offsets is None:
            return self.table[self.key(index)]
        picks = self.offsets + (index if self.in_order else self.key(index))
        return (_add if log else _multiply)(self.table.take(picks, 0), 0)


def _picker(positions: tuple[int, ...]) -> Callable[[Sequence[int]], Any]:
    """``items[p] for p in positions`` in one C call: a tuple, or the item itself for one position
    (``table[i]`` and ``table[(i,)]`` read the same slice)."""
    return itemgetter(*positions) if positions else (lambda items: ())


@dataclass(frozen=True, eq=False)  # never compared: no __eq__ to build at import
class Contraction:
    """One ``einsum`` over slots (no row axis), its result put in slot ``output``; ``product``, when set,
    computes the same as a batched matrix product (:class:`MatrixProduct`)."""

    subscripts: str
    inputs: tuple[int, ...]
    output: int
    product: "MatrixProduct | None" = None


@dataclass(frozen=True, eq=False)  # never compared: no __eq__ to build at import
class MatrixProduct:
    """Two tables contracted over the variables they share and the output lacks, as ``np.matmul``: each is
    put (batch, own, summed) and (batch, summed, own) by a transpose and a reshape, and the product's axes
    put in the output's order. einsum's two-operand loop does not block for the cache; matmul's does
    (water's untabulated questions of 10**5-10**6 additions: about 3x less time in their contractions)."""

    left: tuple[int, ...]  # the first table's axes in (batch, own, summed) order
    right: tuple[int, ...]  # the second's in (batch, summed, own) order
    left_shape: tuple[int, int, int]
    right_shape: tuple[int, int, int]
    shape: tuple[int, ...]  # the product's, (batch..., first's own..., second's own...)
    order: tuple[int, ...]  # the output's axes among those

    def __call__(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        out = _matmul(a.transpose(self.left).reshape(self.left_shape), b.transpose(self.right).reshape(self.right_shape))
        return out.reshape(self.shape).transpose(self.order)

    @staticmethod
    def of(a: tuple[str, ...], b: tuple[str, ...], out: tuple[str, ...],
           cards: Mapping[str, int]) -> "MatrixProduct | None":
        """The matrix product of tables over ``a`` and ``b`` to ``out``, when it is one: every variable of one
        table is in the other or in the output, and at least one is summed."""
        summed = [v for v in a if v in b and v not in out]
        if not summed or any(v not in b and v not in out for v in a) or any(v not in a and v not in out for v in b):
            return None
        batch = [v for v in out if v in a and v in b]
        own_a = [v for v in out if v in a and v not in b]
        own_b = [v for v in out if v in b and v not in a]

        def size(vs: list[str]) -> int:
            return math.prod(cards[v] for v in vs)

        kept = batch + own_a + own_b
        return MatrixProduct(tuple(a.index(v) for v in batch + own_a + summed),
                             tuple(b.index(v) for v in batch + summed + own_b),
                             (size(batch), size(own_a), size(summed)), (size(batch), size(summed), size(own_b)),
                             tuple(cards[v] for v in kept), tuple(kept.index(v) for v in out))


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity (and no __eq__ to build at import)
class RowProgram:
    """A bound answer plan for one row of evidence indices: ``program(index)`` gives its final table.

    The table has one axis per searched variable, in the semiring's numbers (log-weights in log space,
    weights in linear space), unnormalised.
    """

    log: bool
    size: int  # slots
    constants: tuple[tuple[int, np.ndarray], ...]
    gathers: tuple[RowGather, ...]
    contractions: tuple[Any, ...]  # linear space: Contraction; log space: the bound steps, on factors with a row axis of 1
    bound: Bound | None  # log space: the plan's constants and semiring
    result: int

    _slots: tuple[Any, ...] = field(init=False, repr=False, compare=False)  # linear space: the constants in place
    _plain: tuple[Any, ...] = field(init=False, repr=False, compare=False)  # (slot, table, key) per plain gather
    _grouped: tuple[Any, ...] = field(init=False, repr=False, compare=False)  # the grouped gathers
    _calls: tuple[Any, ...] = field(init=False, repr=False, compare=False)  # (subscripts, inputs' picker, output) per einsum

    def __post_init__(self) -> None:
        slots: list[Any] = [None] * self.size
        for slot, array in self.constants:
            slots[slot] = array
        _set = object.__setattr__
        _set(self, "_slots", tuple(slots))
        _set(self, "_plain", tuple((g.slot, g.table, g.key) for g in self.gathers if g.offsets is None))
        _set(self, "_grouped", tuple(g for g in self.gathers if g.offsets is not None))
        _set(self, "_calls", tuple((c.subscripts, _picker(c.inputs) if len(c.inputs) > 1
                                    else (lambda items, i=c.inputs[0]: (items[i],)), c.output, c.product)
                                   for c in self.contractions if isinstance(c, Contraction)))

    def __call__(self, index: Sequence[int]) -> np.ndarray:
        if self.bound is not None:
            if self.result == -1:  # one group of slices is the whole answer (a sensor model given its readings)
                return self.gathers[0].read(index, True)
            return self._run_log(self.bound, index)
        slots = list(self._slots)
        for slot, table, key in self._plain:
            slots[slot] = table[key(index)]
        for g in self._grouped:
            slots[g.slot] = g.read(index, False)
        for subscripts, inputs, output, product in self._calls:
            slots[output] = _einsum(subscripts, *inputs(slots)) if product is None else product(*inputs(slots))
        return slots[self.result]

    def _run_log(self, bound: Bound, index: Sequence[int]) -> np.ndarray:
        arrays = dict(bound.constants)
        for g in self.gathers:
            arrays[g.slot] = g.read(index, True)[None]
        if self.contractions:  # the steps that compute (a pass-through step only renames its input)
            semiring = bound.semiring
            with np.errstate(divide="ignore", under="ignore", invalid="ignore", over="ignore"):
                for step in self.contractions:
                    execute_step(step, arrays, {}, semiring)
        return arrays[self.result][0]


def compile_row(bound: Bound, known: Sequence[str]) -> RowProgram:
    """The row program of a bound ``answer`` plan without soft evidence; ``known`` is the evidence order."""
    position = {name: i for i, name in enumerate(known)}
    if bound.semiring.log:  # factors keep their plan ids; pass-through steps become renamings
        gathers = tuple(_row_gather(g, g.fid, position) for g in bound.gathers)
        alias: dict[int, int] = {}
        steps = []
        for step in bound.steps:
            inputs = tuple(alias.get(fid, fid) for fid in step.step.inputs)
            if step.passthrough:
                alias[step.step.output] = inputs[0]
            else:
                steps.append(replace(step, step=replace(step.step, inputs=inputs)))
        final = alias.get(bound.plan.final, bound.plan.final)
        alone = not steps and not bound.constants and len(gathers) == 1 and gathers[0].slot == final
        return RowProgram(True, 0, (), gathers, tuple(steps), bound, -1 if alone else final)
    slot_of: dict[int, int] = {}
    row_gathers: list[RowGather] = []
    for g in bound.gathers:
        slot_of[g.fid] = len(slot_of)
        row_gathers.append(_row_gather(g, len(slot_of) - 1, position))
    constants = []
    for fid, array in bound.constants.items():
        slot_of[fid] = len(slot_of)
        constants.append((slot_of[fid], array[0]))
    fuser = _Fuser(bound.plan.cards, len(slot_of), FUSE_WORK if bound.plan.cost >= REORDER_FROM else SMALL_FUSE_WORK)
    factor_vars = bound.plan.factor_vars
    exprs: dict[int, tuple[tuple[Leaf, ...], tuple[str, ...]]] = {
        fid: (((slot, factor_vars[fid]),), factor_vars[fid]) for fid, slot in slot_of.items()}
    for step in bound.steps:
        s = step.step
        operands = [exprs.pop(fid) for fid in s.inputs]
        leaves = tuple(leaf for expr in operands for leaf in expr[0])
        if not fuser.small(leaves):  # each input becomes one table; this step stays lazy over them
            leaves = tuple(fuser.materialise(*expr) for expr in operands)
        exprs[s.output] = (leaves, factor_vars[s.output])
    leaves, out_vars = exprs[bound.plan.final]
    if not leaves:  # the empty product: every answer weighs 1
        slot = fuser.fresh()
        constants.append((slot, np.ones(tuple(bound.plan.cards[v] for v in out_vars))))
        leaves = ((slot, out_vars),)
    result = fuser.materialise(leaves, out_vars)[0]
    constants, contractions = _folded(constants, fuser.contractions, result)
    return RowProgram(False, fuser.slots, tuple(constants), tuple(row_gathers), tuple(contractions), None, result)


def _folded(constants: list[tuple[int, np.ndarray]], contractions: list[Contraction],
            result: int) -> tuple[list[tuple[int, np.ndarray]], list[Contraction]]:
    """Contractions of constants only done now, once; the constants left are those still read."""
    values = dict(constants)
    left = []
    for c in contractions:
        if all(i in values for i in c.inputs):
            values[c.output] = _einsum(c.subscripts, *[values[i] for i in c.inputs])
        else:
            left.append(c)
    read = {i for c in left for i in c.inputs} | {result}
    return [(slot, array) for slot, array in values.items() if slot in read], left


def _uses(leaves: Sequence[Leaf], out_vars: tuple[str, ...]) -> dict[str, int]:
    """Per variable, how many leaves have it; the output's count more than all of them (never summed)."""
    uses: dict[str, int] = dict.fromkeys(out_vars, len(leaves) + 1)
    for _, vs in leaves:
        for v in set(vs):
            uses[v] = uses.get(v, 0) + 1
    return uses


def _row_gather(g: Gather, slot: int, position: dict[str, int]) -> RowGather:
    positions = tuple(position[name] for name in g.known)
    if not g.grouped:
        return RowGather(slot, g.table, positions, None)
    members, card = g.table.shape[:2]
    flat = g.table.reshape((members * card,) + g.table.shape[2:])
    in_order = positions == tuple(range(len(position)))
    return RowGather(slot, flat, positions, np.arange(members, dtype=np.intp) * card, in_order)


class _Fuser:
    """Builds the contractions: expressions (products of leaves) stay lazy while one einsum over them is small."""

    def __init__(self, cards: Mapping[str, int], slots: int, fuse_work: int) -> None:
        self.cards = cards
        self.slots = slots
        self.fuse_work = fuse_work
        self.contractions: list[Contraction] = []

    def fresh(self) -> int:
        self.slots += 1
        return self.slots - 1

    def small(self, leaves: Sequence[Leaf]) -> bool:
        names = {v for _, vs in leaves for v in vs}
        work = math.prod(self.cards[v] for v in names) * max(len(leaves), 1)
        return work <= self.fuse_work and len(names) <= len(_LETTERS) and len(leaves) <= MAX_OPERANDS

    def materialise(self, leaves: Sequence[Leaf], out_vars: tuple[str, ...]) -> Leaf:
        """One leaf over ``out_vars`` for the product of ``leaves`` (summing their other variables).

        Over :data:`PAIRWISE_FROM` entries, a leaf's variables that no other leaf and not the output has
        are summed out first, and three or more leaves are contracted two at a time (the pair with the
        smallest result first): einsum loops over every variable of a call at once, and its loop over
        three operands or more is a generic one, a few times slower per entry than its two-operand loops.
        """
        if len(leaves) == 1 and leaves[0][1] == out_vars:
            return leaves[0]
        product = list(leaves)
        if len(product) > 1 and self._entries(product) > PAIRWISE_FROM:
            product = self._private_summed(product, out_vars)
            if len(product) > 2:
                product = self._paired(product, out_vars)
        return self._contract(product, out_vars)

    def _private_summed(self, leaves: Sequence[Leaf], out_vars: tuple[str, ...]) -> list[Leaf]:
        """Each leaf with variables no other leaf and not the output has, summed over them first (one einsum
        of it alone), so the product never loops over them."""
        uses = _uses(leaves, out_vars)
        out = []
        for leaf in leaves:
            kept = tuple(v for v in leaf[1] if uses[v] > 1)
            out.append(leaf if len(kept) == len(leaf[1]) else self._contract([leaf], kept))
        return out

    def _entries(self, leaves: Sequence[Leaf]) -> int:
        return math.prod(self.cards[v] for v in {v for _, vs in leaves for v in vs})

    def _paired(self, leaves: Sequence[Leaf], out_vars: tuple[str, ...]) -> list[Leaf]:
        """Leaves contracted two at a time until two are left, each time the pair whose product, summed over
        what no other leaf and not the output has, is smallest (then fewest entries, then first made).

        Only pairs that share a variable are sized while there are any. A pair's size depends on the other
        leaves only through whether they have its variables, which a contraction of two other leaves does
        not change: each pair is sized once, in a heap."""
        live = dict(enumerate(leaves))
        sets = {n: set(vs) for n, (_, vs) in live.items()}
        uses = _uses(leaves, out_vars)
        heap = [self._pair_key(sets, uses, i, j) for i, j in self._sharing(sets, live)]
        heapq.heapify(heap)
        made = len(leaves)
        while len(live) > 2:
            if not heap:  # no two leaves share a variable: an outer product, of the smallest pair
                heap = [self._pair_key(sets, uses, i, j) for i in live for j in live if i < j]
                heapq.heapify(heap)
            _, _, i, j = heapq.heappop(heap)
            if i not in live or j not in live:
                continue
            a, b = sets.pop(i), sets.pop(j)
            kept = tuple(dict.fromkeys(v for v in live[i][1] + live[j][1] if uses[v] > (v in a) + (v in b)))
            pair = self._contract([live.pop(i), live.pop(j)], kept)
            for v in a:
                uses[v] -= 1
            for v in b:
                uses[v] -= 1
            for v in kept:
                uses[v] += 1
            live[made], sets[made] = pair, set(kept)
            for other in live:
                if other != made and not sets[other].isdisjoint(sets[made]):
                    heapq.heappush(heap, self._pair_key(sets, uses, other, made))
            made += 1
        return list(live.values())

    @staticmethod
    def _sharing(sets: Mapping[int, set[str]], live: Mapping[int, Leaf]) -> set[tuple[int, int]]:
        """The pairs of leaves that share a variable (a pair that shares none makes an outer product)."""
        holders: dict[str, list[int]] = {}
        for n in live:
            for v in sets[n]:
                holders.setdefault(v, []).append(n)
        return {(a, b) for ns in holders.values() for k, a in enumerate(ns) for b in ns[k + 1:]}

    def _pair_key(self, sets: Mapping[int, set[str]], uses: Mapping[str, int], i: int, j: int) -> tuple[int, int, int, int]:
        a, b = sets[i], sets[j]
        cards = self.cards
        size = entries = 1
        for v in a | b:
            entries *= cards[v]
            if uses[v] > (v in a) + (v in b):  # another leaf or the output still has it
                size *= cards[v]
        return size, entries, i, j

    def _contract(self, leaves: Sequence[Leaf], out_vars: tuple[str, ...]) -> Leaf:
        """One einsum of ``leaves`` to a new slot over ``out_vars``."""
        if len(leaves) == 1 and leaves[0][1] == out_vars:
            return leaves[0]
        letters: dict[str, str] = {}
        for _, vs in leaves:
            for v in vs:
                letters.setdefault(v, _LETTERS[len(letters)])
        for v in out_vars:
            letters.setdefault(v, _LETTERS[len(letters)])
        inputs = ",".join("".join(letters[v] for v in vs) for _, vs in leaves)
        slot = self.fresh()
        product = None
        if len(leaves) == 2 and self._entries(leaves) >= MATMUL_FROM:
            product = MatrixProduct.of(leaves[0][1], leaves[1][1], out_vars, self.cards)
        self.contractions.append(Contraction(f"{inputs}->{''.join(letters[v] for v in out_vars)}",
                                             tuple(s for s, _ in leaves), slot, product))
        return slot, out_vars
