name: wooden_easy
path: null
