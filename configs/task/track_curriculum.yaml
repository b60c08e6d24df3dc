# task=track_courses with a curriculum: training starts on open hops (the open board, short hops,
# slow goals) and moves on to the narrow lattices, then to the real-size boards with holes beside
# the turns, with longer hops passed at speed, and ends on whole hard courses: hops along the
# plan of hard boards' courses, past the holes beyond their turns (rl.curriculum). After each
# epoch's evaluation, when its success reaches the stage's advance_at the next stage begins:
# every training env gets the stage's weights of the layout groups and its hop settings. The
# evaluation stays the whole task=track_courses mix (open board, lattices, boards, courses;
# task.env's hops), so the epochs compare. Groups: the config sections of the layouts (layouts:
# the built-in `open`; lattices; boards; courses; generated, empty here). A stage's goal names
# what differs from task.env.
defaults:
  - track_courses
  - _self_

name: track_curriculum
curriculum:
  - weights: {layouts: 1}                          # open hops: no walls near, no holes
    goal: {max_goal_dist: 0.05, goal_speed: [0.03, 0.1], moving_goal_share: 0.3}
    advance_at: 0.5
  - weights: {layouts: 1, lattices: 2}             # corridors of 1.3-4 ball diameters
    goal: {max_goal_dist: 0.07, goal_speed: [0.03, 0.15]}
    advance_at: 0.6
  - weights: {layouts: 1, lattices: 2, boards: 2}  # the boards with holes join
    advance_at: 0.7
  - weights: {lattices: 1, boards: 3}              # the boards, hops of task.env at speed
    advance_at: 0.75
  - weights: {boards: 1, courses: 3}               # whole hard courses: hops along their plans
