# The abstraction over two places, each described by its own map of the same two sensors.
program: places
compose:
  abstraction: {obstacle: obstacle.yaml, wall: wall.yaml}    # place: its map
  behaviours:
    flee: {map: obstacle, goal: {Obs_next: far}}
    follow: {map: wall, goal: {Side_next: left}}
  prediction: {form: table, data: transitions.csv}
