# The learned low level trained where it acts: tracking the plan follower's reference along the
# course of hard boards (rl.tracking.FollowerGoals). An episode follows 0.3 m of a board's
# `course` plan behind the same PlanFollower the benchmarks use (corridor and racing line), from
# rest; the policy chooses every 20 ms (action_repeat 2: at 50 ms cmpc itself falls at the
# turns of these boards, at 10-20 ms it does not); every agent step the goal is where the
# follower's reference is 2 steps on,
# with its velocity, the reference starting 3 cm/s faster than the ball (up to the speed
# profile), scored within 4 mm and 5 mm/s + 10 %, so that holding still or a slow pace misses
# it; a fall ends the episode and costs -1 / (1 - gamma); a ball 3 cm from its goal ends it too.
# The policy sees rays to walls and holes (as task=track) and starts from cmpc's demonstrations
# on the same episodes (handed the follower's reference). Its checkpoint records the goal
# (ahead_steps: 2, boost: 0.03): behind a planner the ddpg controller hands it the same goal.
# Train with rl=ddpg_follow (HER relabelling with the next position: the one-step goals).
# Hard boards of seeds 2200 and up: the suite's hard family uses 1-8 (6-8 held out).
defaults:
  - track
  - _self_

name: track_follow
layouts: []
lattices: []
boards: []
tracking:                # hard boards; episodes track the follower's reference along their course
  - {seed: 2200, count: 6, size: [0.276, 0.231], stretch: 0.3}
tracking_boost: 0.03     # m/s: the reference starts this much faster than the ball
env:
  goal_tolerance: 0.004
  velocity_tolerance: 0.005
  velocity_rel_tolerance: 0.1
action_repeat: 2
max_episode_steps: 150   # env steps of a hop; an episode: chain_hops of them (4.5 s)
