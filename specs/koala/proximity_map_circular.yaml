# The same map with Dir declared circular, so that its Gaussians wrap around the 12 sectors.
# The Koala proximity map of Simonin, Diard and Bessière (IROS 2005), Eq. (1) instantiated:
#   P(Dir Prox Rot Px0..Px15 Dir' Prox') = P(Dir Prox) P(Rot) prod_i P(Px_i | Dir Prox) P(Dir' Prox' | Dir Prox Rot)
# Dir: direction of the nearest obstacle, 12 sectors of 30 degrees, 0 = straight ahead, positive clockwise
# (to the robot's right), 6 = behind. Prox: 0, 1, 2 for a robot centre about 44, 35, 24 cm from it.
# The sensor terms are learned from supervised placements (50 readings each); the prediction term from
# (Dir, Prox, Rot, Dir', Prox') records rebuilt from random exploration with a lag of dt (default 900 ms).
program: koala_proximity_map_circular
variables:
  Dir: {range: [-5, 6], circular: true}   # an angle: distances wrap (beyond the paper, Section IV-A)
  Prox: {range: [0, 2]}
  Rot: {values: [-1, 0, 1]}        # -1 turn left, 0 straight, +1 turn right
  Dir_next: {like: Dir}
  Prox_next: {like: Prox}
  Px: {range: [0, 1023], count: 16}
decomposition:
  - P(Dir Prox)
  - P(Rot)
  - P(Px[i] | Dir Prox) for i in 0..15
  - P(Dir_next Prox_next | Dir Prox Rot)
forms:
  P(Dir Prox): uniform
  P(Rot): uniform
  P(Px[i] | Dir Prox): {learn: {form: gaussian, min_sd: 5}}
  P(Dir_next Prox_next | Dir Prox Rot):
    # One 2-D Gaussian per (Dir, Prox, Rot): its own mean, and one covariance shared by all cells (tied), so that
    # far from the means the comparison of P(Rot | ...) is decided by which mean is nearer the goal (Section IV-A).
    # trim: a record whose Dir_next is more than 3 sectors from its cell's median is left out (a localisation
    # error, or on plain Dir a turn across the -5/6 seam). min_sd: floors (grid units). An unseen (Dir, Prox, Rot)
    # gets the mean of the same (Dir, Rot) at the other Prox values: its Dir' is learned from the same turn, its
    # Prox' is their average, so it seldom wins a goal at the same Prox (the robot prefers an action it has seen).
    # docs/koala-experiment.md compares this with the paper's literal estimator (per-cell covariance).
    learn:
      form: gaussian
      min_sd: {Dir_next: 0.5, Prox_next: 0.3}
      covariance: tied
      trim: {Dir_next: 3}
      unseen: {pooled: [Prox]}
questions:
  localisation: P(Dir Prox | Px0 Px1 Px2 Px3 Px4 Px5 Px6 Px7 Px8 Px9 Px10 Px11 Px12 Px13 Px14 Px15)
  behaviour: P(Rot | Dir Prox Dir_next Prox_next)
map:                               # the Bayesian-map roles (docs/operators.md), for the superposition with the light map
  perception: [Px0, Px1, Px2, Px3, Px4, Px5, Px6, Px7, Px8, Px9, Px10, Px11, Px12, Px13, Px14, Px15]
  location: [Dir, Prox]
  next: [Dir_next, Prox_next]
  action: [Rot]
