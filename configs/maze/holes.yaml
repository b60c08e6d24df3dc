name: holes
path: null
