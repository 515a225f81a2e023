# Not a usable map: the prediction term ignores the action, so no goal can choose Rot.
program: deaf
variables:
  Obs: [near, far]
  Rot: [left, right]
  IrL: [low, high]
  Obs_next: {like: Obs}
decomposition: [P(Obs), P(Rot), P(IrL | Obs), P(Obs_next | Obs)]
forms:
  P(Obs): uniform
  P(Rot): uniform
  P(IrL | Obs): {table: {near: [0.2, 0.8], far: [0.9, 0.1]}}
  P(Obs_next | Obs): {table: {near: [0.7, 0.3], far: [0.2, 0.8]}}
map:
  perception: [IrL]
  location: [Obs]
  next: [Obs_next]
  action: [Rot]
