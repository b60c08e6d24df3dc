# Direction-vector controller (reference, section 4.2.1): tilt along the ball -> target vector,
# accumulated and limited. Gains in degrees: command added per step per metre of distance.
name: direction
gain: 3.0        # deg per m per step
leak: 0.9        # share of the previous command kept (1 = the reference's pure accumulation)
limit_deg: 4.0   # largest commanded tilt
damping: 0.0     # deg per (m/s) of velocity subtracted (0 = the reference)
