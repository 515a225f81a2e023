behaviour: wall_following_right
description: "Keep the wall on the right at a medium distance (Section IV-B)."
map: ../proximity_map.yaml
localisation: localisation
question: behaviour
translation: 20
choose: draw
goal:                          # the first rule whose `when` holds gives the goal
  - when: {Prox: 0}
    set: {Dir_next: 2, Prox_next: 1}
  - when: {Prox: 1}
    set: {Dir_next: 3, Prox_next: 1}
  - when: {Prox: 2}
    set: {Dir_next: 4, Prox_next: 1}
arena: box_room
