# Eight range sensors of different kinds looking at one position: P(Pos | S0 .. S7).
program: fusion
variables:
  Pos: {range: [0, 49]}
  S: {range: [0, 79], count: 8}           # S0 .. S7, readings in 0..79
decomposition:
  - P(Pos)
  - P(S[i] | Pos) for i in 0..7
forms:
  P(Pos): uniform
  P(S[i] | Pos): {gaussian: {mean: "Pos + 10", sd: 3}}     # S0, S4, S6, S7: unbiased
  P(S1 | Pos): {gaussian: {mean: "Pos + 12", sd: "1 + Pos/10"}}  # reads long, noisier far
  P(S2 | Pos): {gaussian: {mean: "1.5*Pos", sd: 2}}         # a gain error
  P(S3 | Pos): {gaussian: {mean: "min(Pos, 30) + 10", sd: 2}}  # saturates at 30
  P(S5 | Pos): {gaussian: {mean: "Pos + 10", sd: "2 if Pos < 25 else 6"}}  # worse beyond 25
questions:
  where: P(Pos | S0 S1 S2 S3 S4 S5 S6 S7)
