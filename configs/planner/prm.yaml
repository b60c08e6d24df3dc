# probabilistic roadmap (reference 2.7.2)
# planners.build(name, maze, **the other keys)
name: prm
samples: 400   # uniform samples over the free space
k: 10   # nearest neighbours tried per sample
radius: null   # also join samples this close (metres); null: k-nearest only
