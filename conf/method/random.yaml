# Random baseline of the Robotarium experiments (brief §8):
#   s_e* = argmax_i [100 − c1·s_i1·d − c2·s_i2·n_a·u_hp],  s_i1 ~ N(mean1, sd), s_i2 ~ N(mean2, sd)
# over the four composite strategies; d = leader to treasure, n_a = aliens sensed, u_hp = the
# HP one alien attack takes. The brief gives only the form: the numbers are [gutlab] choices.
name: random
profile: robotarium
c1: 1.0        # [gutlab] weight of the energy-dependent term (distance to go)
c2: 1.0        # [gutlab] weight of the health-dependent term (damage exposure)
mean1: 1.0     # [gutlab] "different means" (§8): energy term
mean2: 2.0     # [gutlab] health term
sd: 0.5        # [gutlab] one standard deviation for both
