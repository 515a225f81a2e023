# A hand-made Bayesian map of another place: a wall on one side, seen by the same two sensors.
program: wall
variables:
  Side: [left, right]
  Rot: [left, right]
  IrL: [low, high]
  IrR: [low, high]
  Side_next: {like: Side}
decomposition: [P(Side), P(Rot), P(IrL | Side), P(IrR | Side), P(Side_next | Rot Side)]
forms:
  P(Side): {table: [0.5, 0.5]}
  P(Rot): uniform
  P(IrL | Side): {table: {left: [0.1, 0.9], right: [0.8, 0.2]}}
  P(IrR | Side): {table: {left: [0.8, 0.2], right: [0.1, 0.9]}}
  P(Side_next | Rot Side):
    table:
      left: {left: [0.9, 0.1], right: [0.3, 0.7]}
      right: {left: [0.7, 0.3], right: [0.1, 0.9]}
map:
  perception: [IrL, IrR]
  location: [Side]
  next: [Side_next]
  action: [Rot]
  behaviours:
    follow: {goal: {Side_next: left}}
