"""The small specs of issue 24 that asked for gigabytes or minutes, for tests/test_hostile_budgets.py.

``build(folder)`` writes them into ``folder`` and returns the cases (hostile_corpus.Case): each must be
refused in one located line naming the limit (``says``), within 1 GiB and 10 s. Before the whole-program
budgets, the audit measured: 4 tables of 4096 x 4096 (under 1 KB here, 2 KB there) peaked at 3.27 GB in
``ask``; 12 of them 9.4 GB and 30 s; a time template of 200 steps of 10,000 values passed 2 GB and died in a
MemoryError traceback; 100 families of 10,000 ran for minutes; ``round(A, -999999999)`` never finished; 4
deterministic terms of 200,000 cells took 80 s.
"""

from __future__ import annotations

from pathlib import Path

from hostile_corpus import Case


def chain_of_tables(count: int, card: int = 4096) -> str:
    """V0 -> V1 -> ... -> V{count}: ``count`` gaussian terms of card x card entries each, and a question."""
    names = [f"V{i}" for i in range(count + 1)]
    lines = ["variables:", *(f"  {v}: {{range: [0, {card - 1}]}}" for v in names),
             "decomposition: [" + ", ".join([f"P({names[0]})"] + [f"P({b} | {a})" for a, b in zip(names, names[1:])])
             + "]", "forms:", f"  P({names[0]}): uniform",
             *(f"  P({b} | {a}): {{gaussian: {{mean: \"{a}\", sd: 3}}}}" for a, b in zip(names, names[1:]))]
    return "\n".join(lines) + "\n"


def time_template(steps: int, values: int) -> str:
    """A chain of ``steps`` steps of a variable of ``values`` values: each transition a values x values table."""
    return (f"time:\n  steps: {steps}\n  variables:\n    X: {{range: [0, {values - 1}]}}\n"
            "  initial:\n    - P(X[t])\n  transition:\n    - P(X[t] | X[t-1])\n"
            f"forms:\n  P(X[t]): uniform\n  P(X[t] | X[t-1]): {{gaussian: {{mean: {values // 2}, sd: 2}}}}\n")


def families(count: int, size: int) -> str:
    """``count`` families of ``size`` two-valued variables, each member its own uniform term."""
    return "\n".join(["variables:", *(f"  F{i}_: {{labels: [a, b], count: {size}}}" for i in range(count)),
                      "decomposition:", *(f"  - P(F{i}_[j]) for j in 0..{size - 1}" for i in range(count)),
                      "forms:", *(f"  P(F{i}_[j]): uniform" for i in range(count))]) + "\n"


ROUND = ("variables:\n  A: {range: [0, 3]}\n  B: {range: [0, 3]}\ndecomposition: [P(A), P(B | A)]\n"
         "forms:\n  P(A): uniform\n  P(B | A): {deterministic: \"round(A, -999999999)\"}\n")


def deterministic_terms(count: int) -> str:
    """``count`` deterministic terms over the 200,000 cells of X (400) x Y (500), each a 1,000-character
    expression of 554 operations."""
    expression = "max(" + ", ".join(["X*Y % 7"] * 110) + ") % 2"
    lines = ["variables:", "  X: {range: [0, 399]}", "  Y: {range: [0, 499]}", *(f"  Z{i}: [0, 1]" for i in range(count)),
             "decomposition: [P(X), P(Y), " + ", ".join(f"P(Z{i} | X Y)" for i in range(count)) + "]",
             "forms:", "  P(X): uniform", "  P(Y): uniform",
             *(f"  P(Z{i} | X Y): {{deterministic: \"{expression}\"}}" for i in range(count))]
    return "\n".join(lines) + "\n"


def build(folder: Path) -> list[Case]:
    folder.mkdir(parents=True, exist_ok=True)

    def write(name: str, text: str) -> str:
        (folder / name).write_text(text)
        return str(folder / name)

    digits = "constants: {N: " + "9" * 5000 + "}\nvariables:\n  A: [x, y]\ndecomposition: [P(A)]\nforms:\n  P(A): uniform\n"
    return [
        Case("4 tables of 4096 x 4096", ("ask", write("four.yaml", chain_of_tables(4)), "P(V0 | V4=5)"),
             says="four.yaml:7: decomposition[1]: P(V1 | V0): entries of the program's tables together"),
        Case("12 tables of 4096 x 4096", ("ask", write("twelve.yaml", chain_of_tables(12)), "P(V0 | V12=5)"),
             says="twelve.yaml:15: decomposition[1]: P(V1 | V0): entries of the program's tables together"),
        Case("--memory 256M on 4 tables, the program limit raised",
             ("ask", write("four_m.yaml", chain_of_tables(4)), "P(V0 | V4=5)", "--memory", "256M", "--max",
              "program_entries=80M"), says="P(V0 | V4) reads 5 term tables of 67,112,960 entries together"),
        Case("time: 200 steps of 10,000 values", ("ask", write("time.yaml", time_template(200, 10_000)),
                                                 "P(X0 | X199=5)"),
             says="time.yaml:8: time: transition[0]: the table of P(X1 | X0) would hold 100,000,000 entries"),
        Case("time: 200 steps of 4,000 values", ("ask", write("time4k.yaml", time_template(200, 4_000)),
                                                "P(X0 | X199=5)"),
             says="time4k.yaml:8: time: transition[0]: P(X2 | X1): entries of the program's tables together "
                  "(families and time steps unrolled): 32,004,000 is more than the limit program_entries = 16,777,216"),
        Case("100 families of 10,000", ("ask", write("families.yaml", families(100, 10_000)), "P(F0_0)"),
             says="families.yaml:4: variables: F2_: variables of the program (families and time steps unrolled): "
                  "30,000 is more than the limit program_variables = 20,000"),
        Case("round(A, -999999999)", ("ask", write("round.yaml", ROUND), "P(B)"),
             says="round.yaml:7: deterministic P(B | A) at A=0: round(x, n) takes n from -400 to 400, got -999999999"),
        Case("4 deterministic terms of 200,000 cells", ("check", write("det.yaml", deterministic_terms(4))),
             says="det.yaml:12: deterministic P(Z0 | X Y): steps of the program's expressions together "
                  "(operations x cells): 112,400,000 is more than the limit expression_steps = 5,000,000"),
        Case("--max int_digits=6000 and a 5000-digit constant",
             ("check", write("digits.yaml", digits), "--max", "int_digits=6000"),
             says="--max int_digits=6000: 6,000 is more than the maximum of int_digits, 4,000"),
        Case("--max int_digits=4000 and a 5000-digit constant",
             ("check", str(folder / "digits.yaml"), "--max", "int_digits=4000"),
             says="digits.yaml:1: digits of an integer: 5,000 is more than the limit int_digits = 4,000"),
        Case("--max spec_bytes=999999999999999G", ("check", str(folder / "digits.yaml"), "--max",
                                                  "spec_bytes=999999999999999G"),
             says="is more than the maximum of spec_bytes, 1,073,741,824"),
        Case("sd: 1e308", ("ask", write("sd.yaml", "variables:\n  A: {range: [0, 3]}\ndecomposition: [P(A)]\nforms:\n"
                                                   "  P(A): {gaussian: {mean: 0, sd: 1e308}}\n"), "P(A)"),
             says="sd.yaml:5: gaussian of P(A): sd 1e+308 is too large for floats (its square overflows)"),
    ]
