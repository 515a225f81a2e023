"""The inference engine: plan from structure, bind tables, execute under a semiring.

- :mod:`.plan` — structure only: barren pruning, elimination order, steps and their sizes;
- :mod:`.bind` — the terms' tables become a plan's operands (slices, folded constants);
- :mod:`.semiring`, :mod:`.steps`, :mod:`.execute` — one executor, sum-product in linear or
  log space and max-product (max-sum in log space);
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
