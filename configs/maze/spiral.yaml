name: spiral
path: null
