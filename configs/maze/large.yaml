name: large
path: null
