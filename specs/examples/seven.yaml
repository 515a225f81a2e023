# A seven-variable network for EM through missing cells (tests/test_learn_em.py, bench/learn_em.py).
program: seven
variables:
  A: [a0, a1]
  B: [b0, b1, b2]
  C: [c0, c1]
  D: [d0, d1]
  E: [e0, e1, e2]
  F: [f0, f1]
  G: [g0, g1]
decomposition: [P(A), P(B), P(C | A B), P(D | C), P(E | C), P(F | D E), P(G | F A)]
forms:
  P(A): {table: [0.3, 0.7]}
  P(B): {table: [0.5, 0.3, 0.2]}
  P(C | A B): {table: {a0: {b0: [0.9, 0.1], b1: [0.4, 0.6], b2: [0.2, 0.8]},
                       a1: {b0: [0.7, 0.3], b1: [0.1, 0.9], b2: [0.5, 0.5]}}}
  P(D | C): {table: {c0: [0.8, 0.2], c1: [0.25, 0.75]}}
  P(E | C): {table: {c0: [0.6, 0.3, 0.1], c1: [0.1, 0.3, 0.6]}}
  P(F | D E): {table: {d0: {e0: [0.9, 0.1], e1: [0.6, 0.4], e2: [0.3, 0.7]},
                       d1: {e0: [0.5, 0.5], e1: [0.2, 0.8], e2: [0.05, 0.95]}}}
  P(G | F A): {table: {f0: {a0: [0.7, 0.3], a1: [0.4, 0.6]}, f1: {a0: [0.2, 0.8], a1: [0.9, 0.1]}}}
