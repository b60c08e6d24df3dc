# the layout's own course as the plan, checked against the C-space (metric boards with a course)
# planners.build(name, maze, **the other keys)
name: course
repair: true   # replace a segment that breaks a clearance by the shortest way round (logged,
               # named in the planner's stats["repairs"]); false: refuse such a course
strict: false  # true: refuse a course that breaks any clearance (the error names every segment)
join: 0.02     # m: a start this close to the course (in sight) joins it where it is; a start
               # farther off joins at the first waypoint. Every later waypoint is passed in order
