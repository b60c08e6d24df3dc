name: rooms
path: null
