# Our DDPG policy trained on the local task (reference, section 4.2.4).
# Train it first: python -m experiments.train task=local
name: ddpg
checkpoint: checkpoints/ddpg_local.pt
action_repeat: null   # steps each action is held; null: the value stored in the checkpoint
