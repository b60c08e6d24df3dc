name: wooden_hard
path: null
