name: wooden
path: null
