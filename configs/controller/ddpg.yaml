# Our DDPG policy (reference, section 4.2.4), trained with velocity goals on boards of every kind:
#   python -m experiments.train task=local_vel rl=ddpg_vel export=checkpoints/ddpg_local_vel.pt
# The reference's position-goal policy: controller.checkpoint=checkpoints/ddpg_local.pt
name: ddpg
checkpoint: checkpoints/ddpg_local_vel.pt
action_repeat: null   # steps each action is held; null: the value stored in the checkpoint
