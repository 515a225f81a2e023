"""Gibbs sampling over the hidden variables, many chains at once, a colour class per numpy update.

A block is the hidden Left variables of one term (a term with several Left
variables is sampled as one block), grown by the blocks of its children
while it has at most ``BLOCK_SIZE`` configurations. A block's full
conditional is the product of the factors that mention it: its terms, its
children's terms and its likelihoods, each evaluated at the chain's current
values of the other variables. Blocks that share no factor (non-adjacent
in the moral graph) are conditionally independent given the rest, so a
greedy colouring of that graph gives classes of blocks that can all be
drawn at once: one gather of precomputed tables, one (optional) reduction
and one inverse-CDF draw move a whole colour class in every chain.

Each chain starts from a state drawn by sampling-importance-resampling of
likelihood-weighting draws, so every chain starts where the joint is
positive (and stays there) and independent of the other chains. Where the
chains cannot move (deterministic or near-deterministic terms), the answer
degrades to that resampling estimate: the effective size then comes out
near the number of chains, and the resampling's bias (falling as
1/STARTS_PER_CHAIN) is not in the standard error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .answer import ApproximateAnswer
from .importance import CHUNK_ENTRIES, draw_weighted
from .model import ApproximationError, Model, sliced_log_table

CHAINS = 256
BURN_IN_FRACTION = 0.25  # burn-in sweeps, as a fraction of the kept sweeps
MIN_BURN_IN = 20
ROUNDING = 1e-12  # standard errors below this are rounding, not spread
MERGED_ENTRIES = 1 << 12  # a block's factors are summed into one table when it stays this small
BLOCK_SIZE = 16  # most configurations of a block grown from a term and its children
STARTS_PER_CHAIN = 128  # likelihood-weighting draws per chain to choose its starting state from


@dataclass(frozen=True)
class Factor:
    names: tuple[str, ...]
    log_table: np.ndarray


@dataclass(frozen=True)
class ColourClass:
    """Everything one vectorised update of a class of conditionally independent blocks needs.

    Pair p is (block, factors mentioning it: all of them when their product
    over the block and its Markov blanket is small, else one); ``tables``
    holds, flat and one after the other, each pair's log product as an
    (other variables' configuration, block configuration) matrix padded to
    ``width`` columns with -inf.
    """

    tables: np.ndarray  # the pairs' matrices, flattened and concatenated
    offsets: np.ndarray  # (pairs,) where each pair's matrix starts
    other: np.ndarray  # (pairs, most others) state columns of the other variables (padding: the zero column)
    strides: np.ndarray  # (pairs, most others) their row-major strides (padding: 0)
    starts: np.ndarray  # (blocks,) first pair of each block (pairs are grouped by block)
    decode: np.ndarray  # (blocks, width, most block variables) the value of each block variable
    targets: np.ndarray  # (blocks * most block variables,) state columns written (padding: the trash column)
    width: int


def gibbs_sampling(model: Model, samples: int, rng: np.random.Generator, chains: int = CHAINS,
                   block_size: int = BLOCK_SIZE) -> ApproximateAnswer:
    """Estimate P(search | evidence) from ``samples`` states (after burn-in) of ``chains`` chains.

    The standard error comes from the spread between chains: each chain's
    average is one draw of a random variable whose mean is (after burn-in) the
    answer, and the chains are independent, so var(mean of chains) =
    var(chain averages) / chains, estimated with the sample variance of the
    chain averages (255 degrees of freedom at 256 chains). Unlike batch means
    it needs no model of the autocorrelation within a chain, and chains that
    mix slowly or stay stuck in different modes show up as a large spread
    (a chain that cannot move at all still counts as one independent draw,
    its start being a resampled likelihood-weighting draw). It cannot see a
    mode that no chain reaches (bench/results/approximate.md measures such
    cases). When the searched variables lie in one block, each
    sweep adds the block's full conditional (Rao-Blackwellised), not the
    indicator of the drawn value.
    """
    hidden = model.hidden
    column = {n: i for i, n in enumerate(hidden)}
    factors = _factors(model)
    blocks = _blocks(model, block_size)
    groups = _colouring(blocks, factors)
    classes = [_colour_class(group, factors, column, model.cards, len(hidden)) for group in groups]
    block_of = _search_block(model, groups)
    state = _start(model, hidden, chains, rng)
    kept = max(1, math.ceil(samples / chains))
    burn = max(MIN_BURN_IN, int(BURN_IN_FRACTION * kept))
    size = math.prod(model.search_shape)
    totals = np.zeros((chains, size))
    rows = np.arange(chains)
    for sweep in range(burn + kept):
        for colour, cls in enumerate(classes):
            conditional = _update(cls, state, rng, want=block_of is not None and block_of[0] == colour)
            if sweep >= burn and conditional is not None and block_of is not None:
                totals += _search_marginal(conditional[:, block_of[1]], groups[block_of[0]][block_of[1]], model)
        if sweep >= burn and block_of is None:
            flat = np.ravel_multi_index([state[:, column[n]] for n in model.search], model.search_shape)
            np.add.at(totals, (rows, flat), 1.0)
    means = totals / kept
    probs = means.mean(axis=0)
    stderr = means.std(axis=0, ddof=1) / math.sqrt(chains)
    spread = float((stderr**2).sum())
    # None where the chains agree to rounding (the searched block's conditional the same in every state)
    ess = float((probs * (1 - probs)).sum() / spread) if spread > ROUNDING**2 else None
    shape = model.search_shape
    return ApproximateAnswer(probs.reshape(shape), "gibbs", stderr=stderr.reshape(shape), samples=kept * chains,
                             effective_samples=ess)


def _factors(model: Model) -> list[Factor]:
    """The terms with the evidence sliced in, and the likelihoods of hidden variables; constants left out."""
    out = []
    for form in model.terms:
        names, table = sliced_log_table(form, model.evidence)
        if names:
            out.append(Factor(names, table))
    out += [Factor((n,), w) for n, w in model.log_likelihood.items() if n not in model.evidence]
    return out


def _blocks(model: Model, most: int) -> list[tuple[str, ...]]:
    """A partition of the hidden variables into blocks drawn jointly.

    Each term's hidden Left variables form one block (a joint Left side is
    never split); walking the terms parents first, a block also takes in the
    not yet taken blocks of its children while its configurations stay at
    most ``most``: a variable and the children it strongly determines then
    move together, where one at a time they could not move at all.
    """
    own = [tuple(v.name for v in form.scope.left if v.name not in model.evidence) for form in model.terms]
    children: dict[str, list[int]] = {}
    for t, form in enumerate(model.terms):
        for var in form.scope.right:
            children.setdefault(var.name, []).append(t)
    taken: set[int] = set()
    blocks = []
    for t, names in enumerate(own):
        if not names or t in taken:
            continue
        taken.add(t)
        block, size = list(names), math.prod(model.cards[n] for n in names)
        for c in (c for n in names for c in children.get(n, ())):
            extra = math.prod(model.cards[n] for n in own[c])
            if c not in taken and own[c] and size * extra <= most:
                taken.add(c)
                block += own[c]
                size *= extra
        blocks.append(tuple(block))
    return blocks


def _colouring(blocks: list[tuple[str, ...]], factors: list[Factor]) -> list[list[tuple[str, ...]]]:
    """Greedy colouring of the blocks' conflict graph (two blocks conflict when a factor mentions both)."""
    block_of = {n: i for i, b in enumerate(blocks) for n in b}
    neighbours: list[set[int]] = [set() for _ in blocks]
    for factor in factors:
        touched = {block_of[n] for n in factor.names}
        for i in touched:
            neighbours[i] |= touched - {i}
    colour: list[int] = []
    for i in range(len(blocks)):
        used = {colour[j] for j in neighbours[i] if j < i}
        colour.append(next(c for c in range(len(blocks) + 1) if c not in used))
    return [[b for b, c in zip(blocks, colour) if c == k] for k in range(max(colour, default=-1) + 1)]


def _colour_class(group: list[tuple[str, ...]], factors: list[Factor], column: dict[str, int],
                  cards: Mapping[str, int], zero: int) -> ColourClass:
    """Precompute the tables of one colour class; state column ``zero`` is always 0, ``zero + 1`` is trash."""
    width = max(math.prod(cards[n] for n in b) for b in group)
    most_vars = max(len(b) for b in group)
    tables, others, starts = [], [], []
    offsets: list[int] = []
    offset = 0
    mentioning: dict[str, list[int]] = {}
    for f, factor in enumerate(factors):
        for name in factor.names:
            mentioning.setdefault(name, []).append(f)
    for block in group:
        starts.append(len(offsets))
        touching = [factors[f] for f in sorted({f for n in block for f in mentioning[n]})]
        outside = {n for f in touching for n in f.names if n not in block}
        merged = width * math.prod(cards[n] for n in outside) <= MERGED_ENTRIES
        for pair in ([touching] if merged else [[f] for f in touching]):
            matrix, other = _pair_matrix(block, pair, cards, width)
            tables.append(matrix.T.ravel())  # one row of width values per configuration of the others
            offsets.append(offset)
            others.append(other)
            offset += matrix.size
    most_others = max((len(o) for o in others), default=0)
    other_cols = np.full((len(others), max(1, most_others)), zero, dtype=np.intp)
    strides = np.zeros((len(others), max(1, most_others)), dtype=np.intp)
    for p, other in enumerate(others):
        shape = [cards[n] for n in other]
        for j, name in enumerate(other):
            other_cols[p, j] = column[name]
            strides[p, j] = math.prod(shape[j + 1:])
    decode = np.zeros((len(group), width, most_vars), dtype=np.intp)
    targets = np.full((len(group), most_vars), zero + 1, dtype=np.intp)
    for b, block in enumerate(group):
        block_shape = tuple(cards[n] for n in block)
        size = math.prod(block_shape)
        decode[b, :size, : len(block)] = np.stack(np.unravel_index(np.arange(size), block_shape), axis=1)
        targets[b, : len(block)] = [column[n] for n in block]
    return ColourClass(np.concatenate(tables), np.asarray(offsets, dtype=np.intp),
                       other_cols, strides, np.asarray(starts, dtype=np.intp), decode, targets.ravel(), width)


def _pair_matrix(block: tuple[str, ...], factors: list[Factor], cards: Mapping[str, int],
                 width: int) -> tuple[np.ndarray, tuple[str, ...]]:
    """The product of some factors mentioning the block, as a (block configuration, configuration of their
    other variables) matrix of log values, rows padded to ``width``."""
    other = tuple(dict.fromkeys(n for f in factors for n in f.names if n not in block))
    axes = list(block) + list(other)
    total = np.zeros(tuple(cards[n] for n in axes))
    for factor in factors:
        mine = [n for n in axes if n in factor.names]
        table = np.transpose(factor.log_table, [factor.names.index(n) for n in mine])
        total = total + table.reshape(tuple(cards[n] if n in factor.names else 1 for n in axes))
    matrix = total.reshape(math.prod(cards[n] for n in block), -1)
    padded = np.full((width, matrix.shape[1]), -np.inf)  # padding rows: configurations the block does not have
    padded[: matrix.shape[0]] = matrix
    return padded, other


def _update(cls: ColourClass, state: np.ndarray, rng: np.random.Generator, want: bool) -> np.ndarray | None:
    """Draw every block of the class in every chain from its full conditional (in place).

    Returns the conditionals, (chains, blocks, width), when ``want``.
    """
    index = (state[:, cls.other] * cls.strides).sum(axis=-1)  # (chains, pairs)
    start = cls.offsets + index * cls.width  # where each pair's row for the chain's other values starts
    logits = cls.tables[start[:, :, None] + np.arange(cls.width)]  # (chains, pairs, width); padding -inf
    if cls.starts.size < cls.offsets.size:  # some block has several pairs: add them up
        logits = np.add.reduceat(logits, cls.starts, axis=1)  # (chains, blocks, width)
    logits -= logits.max(axis=2, keepdims=True)
    with np.errstate(under="ignore"):
        weights = np.exp(logits, out=logits)
    conditional = weights / weights.sum(axis=2, keepdims=True) if want else None
    cumulative = np.cumsum(weights, axis=2, out=weights)
    u = rng.random(cumulative.shape[:2]) * cumulative[:, :, -1]
    drawn = np.minimum((cumulative <= u[:, :, None]).sum(axis=2), cls.width - 1)  # (chains, blocks)
    values = cls.decode[np.arange(cls.decode.shape[0]), drawn]  # (chains, blocks, most block variables)
    state[:, cls.targets] = values.reshape(state.shape[0], -1)
    return conditional


def _search_block(model: Model, groups: list[list[tuple[str, ...]]]) -> tuple[int, int] | None:
    """(colour, position in its class) of the block holding every searched variable, if one does."""
    for colour, group in enumerate(groups):
        for position, block in enumerate(group):
            if set(model.search) <= set(block):
                return colour, position
    return None


def _search_marginal(conditional: np.ndarray, block: tuple[str, ...], model: Model) -> np.ndarray:
    """(chains, block width) conditionals summed to the searched variables, flattened in search order."""
    shape = tuple(model.cards[n] for n in block)
    size = math.prod(shape)
    probs = conditional[:, :size].reshape((conditional.shape[0],) + shape)
    keep = [block.index(n) for n in model.search]
    drop = tuple(1 + i for i in range(len(block)) if i not in keep)
    summed = probs.sum(axis=drop) if drop else probs
    remaining = [i for i in range(len(block)) if i in keep]
    order = [remaining.index(block.index(n)) for n in model.search]
    return np.transpose(summed, [0] + [1 + i for i in order]).reshape(conditional.shape[0], -1)


def _start(model: Model, hidden: tuple[str, ...], chains: int, rng: np.random.Generator) -> np.ndarray:
    """Starting states, (chains, hidden + 2), by sampling-importance-resampling: each chain resamples its own
    ``STARTS_PER_CHAIN`` likelihood-weighting draws by weight, so the chains start independent of each other
    and near the answer (SIR's bias falls as 1/STARTS_PER_CHAIN). A chain whose draws all have weight 0
    starts where another chain does. Drawn in chunks of chains, as likelihood weighting draws its samples."""
    per_chunk = max(1, CHUNK_ENTRIES // (STARTS_PER_CHAIN * max(1, len(hidden))))
    state = np.zeros((chains, len(hidden) + 2), dtype=np.intp)
    stuck = np.zeros(chains, dtype=bool)
    for first in range(0, chains, per_chunk):
        count = min(per_chunk, chains - first)
        values, log_w = draw_weighted(model, count * STARTS_PER_CHAIN, rng)
        log_w = log_w.reshape(count, STARTS_PER_CHAIN)
        chosen = _resample(log_w, rng) + np.arange(count) * STARTS_PER_CHAIN
        for i, name in enumerate(hidden):
            state[first:first + count, i] = values[name][chosen]
        stuck[first:first + count] = log_w.max(axis=1) == -np.inf
    if stuck.all():
        raise ApproximationError(
            f"gibbs: none of {chains * STARTS_PER_CHAIN:,} likelihood-weighting draws has positive probability "
            f"given {model.describe_evidence()}, so there is no state to start the chains from: the evidence is "
            "impossible, or reached only through near-deterministic terms. Ask exactly instead")
    if stuck.any():
        state[stuck] = state[rng.choice(np.flatnonzero(~stuck), size=int(stuck.sum()))]
    return state


def _resample(log_w: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One column index per row, drawn in proportion to the row's weights (a row of zeros gives any index)."""
    top = log_w.max(axis=1, keepdims=True)
    with np.errstate(under="ignore", invalid="ignore"):
        w = np.exp(log_w - np.where(np.isfinite(top), top, 0.0))
    cumulative = np.cumsum(w, axis=1)
    u = rng.random(log_w.shape[0]) * cumulative[:, -1]
    return np.minimum((cumulative <= u[:, None]).sum(axis=1), log_w.shape[1] - 1)
