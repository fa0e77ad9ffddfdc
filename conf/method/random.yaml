# Random baseline of the Robotarium experiments (brief §8):
#   s_e* = argmax_i [100 − c1·s_i1·d − c2·s_i2·n_a·u_hp],  s_i1, s_i2 ~ N(0, 1)
# over the four composite strategies; d = leader to treasure, n_a = aliens sensed, u_hp = the
# HP one alien attack takes. The brief gives only the form: the numbers are [gutlab] choices.
# The brief's Gaussians have "different means" and a deviation, but a mean adds the same to
# every strategy's score and a shared deviation scales them all alike: neither can change the
# argmax, so they are not knobs here (only c1 : c2 is).
name: random
profile: robotarium
c1: 1.0        # [gutlab] weight of the energy-dependent term (distance to go)
c2: 1.0        # [gutlab] weight of the health-dependent term (damage exposure)
