"""The inference engine: plan from structure, bind tables, execute under a semiring.

- :mod:`.model` — what the engine derives from a program's terms, once per program;
- :mod:`.plan` — structure only: barren pruning, elimination order, steps and their sizes;
- :mod:`.compiler` — a question's plans against the model, checked and bound when first needed;
- :mod:`.answerers` — one answerer per strategy, and the one rule (``choose``) that picks them;
- :mod:`.evidence` — a question's evidence read and checked (values, index rows, soft weights);
- :mod:`.bind` — the terms' tables become a plan's operands (slices, folded constants);
- :mod:`.semiring`, :mod:`.steps`, :mod:`.execute` — the algebra (``SUM``/``MAX`` reductions, ``LINEAR``/``LOG``
  numbers) and the executor of a bound plan on rows;
- :mod:`.einsum` — numpy's einsum entry point, for every module that contracts;
- :mod:`.rows` — a bound answer plan compiled for one row of evidence indices (a few numpy calls);
- :mod:`.once` — a question's first answer, run once from the tables without binding or compiling;
- :mod:`.tables` — a program's term tables as questions bind them, derived once per program;
- :mod:`.backward` — the most probable configuration and exact samples from a recorded run;
- :mod:`.ancestral` — joint draws from a whole program;
- :mod:`.tabulate` — answers for every Known configuration, when asked for;
- :mod:`.budget` — the memory budget, checked before anything is allocated;
- :mod:`.oracle` — brute-force enumeration and naive elimination, in log space: the tests' reference.

The engine imports only the forms' protocol, variables, errors and log-space helpers.
"""
