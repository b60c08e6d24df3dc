# Our DDPG policy (reference, section 4.2.4). The shipped one (controllers.ddpg.DEFAULT_CHECKPOINT)
# sees the board around the ball and tracks the plan follower's reference every 20 ms as a
# residual over cmpc (docs/learning.md, task=track_follow):
#   python -m experiments.train task=track_follow rl=ddpg_follow +variant=rays_residual \
#       task.residual.scale=0.25 task.budget.n_epochs=5 export=checkpoints/ddpg_track_follow_residual.pt
# Others: controller.checkpoint=checkpoints/ddpg_track.pt (hops), ddpg_track_courses.pt,
# ddpg_track_dr.pt, ddpg_local_vel.pt (velocity goals), ddpg_local.pt (the reference's position goals)
name: ddpg
checkpoint: checkpoints/ddpg_track_follow_residual.pt
action_repeat: null   # steps each action is held; null: the value stored in the checkpoint
