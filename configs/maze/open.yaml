name: open
path: null
