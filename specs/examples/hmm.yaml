# A hidden Markov model over T = 50 steps, written with constants and index arithmetic.
program: hmm
constants: {T: 50}
variables:
  X: {labels: [s0, s1, s2], count: T}  # hidden states X0 .. X49
  Y: {labels: [a, b], count: T}        # observations Y0 .. Y49
decomposition:
  - P(X[0])
  - P(X[i] | X[i-1]) for i in 1..T-1
  - P(Y[i] | X[i]) for i in 0..T-1
forms:
  P(X[0]): {table: [0.5, 0.3, 0.2]}
  P(X[i] | X[i-1]):                    # one table for all 49 transitions
    table: {s0: [0.8, 0.15, 0.05], s1: [0.1, 0.7, 0.2], s2: [0.25, 0.25, 0.5]}
  P(Y[i] | X[i]):
    table: {s0: [0.9, 0.1], s1: [0.4, 0.6], s2: [0.05, 0.95]}
questions:
  filter: P(X[T-1] | Y[0..T-1])        # filtering at the last step (= smoothing there)
  states: P(X[0..T-1] | Y[0..T-1])    # the whole hidden path (its best: Viterbi)
