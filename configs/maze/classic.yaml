name: classic
path: null
