# A hand-made Bayesian map: where is the light, seen by one luminosity sensor?
program: light
variables:
  Light: [ahead, side, behind]
  Rot: [left, right]
  Lum: [dark, dim, bright]
  Light_next: {like: Light}
decomposition: [P(Light), P(Rot), P(Lum | Light), P(Light_next | Rot Light)]
forms:
  P(Light): {table: [0.2, 0.3, 0.5]}
  P(Rot): uniform
  P(Lum | Light):
    table: {ahead: [0.1, 0.2, 0.7], side: [0.3, 0.5, 0.2], behind: [0.8, 0.15, 0.05]}
  P(Light_next | Rot Light):
    table:
      left: {ahead: [0.6, 0.3, 0.1], side: [0.5, 0.4, 0.1], behind: [0.1, 0.6, 0.3]}
      right: {ahead: [0.3, 0.5, 0.2], side: [0.2, 0.3, 0.5], behind: [0.1, 0.2, 0.7]}
map:
  perception: [Lum]
  location: [Light]
  next: [Light_next]
  action: [Rot]
  behaviours:
    seek: {goal: {Light_next: ahead}}
