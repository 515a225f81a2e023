# The hidden Markov model of hmm.yaml written as a time template: one slice, unrolled on load.
program: hmm_time
constants: {T: 50}
time:
  steps: T                      # t = 0 .. T-1
  variables:                    # one copy a step: X0 .. X49, Y0 .. Y49
    X: {labels: [s0, s1, s2]}
    Y: {labels: [a, b]}
  initial:                      # step 0
    - P(X[t])
    - P(Y[t] | X[t])
  transition:                   # steps 1 .. T-1
    - P(X[t] | X[t-1])
    - P(Y[t] | X[t])
forms:
  P(X[t]): {table: [0.5, 0.3, 0.2]}
  P(X[t] | X[t-1]):
    table: {s0: [0.8, 0.15, 0.05], s1: [0.1, 0.7, 0.2], s2: [0.25, 0.25, 0.5]}
  P(Y[t] | X[t]):               # one form for the emission of every step
    table: {s0: [0.9, 0.1], s1: [0.4, 0.6], s2: [0.05, 0.95]}
questions:
  filter: P(X[T-1] | Y[0..T-1])
