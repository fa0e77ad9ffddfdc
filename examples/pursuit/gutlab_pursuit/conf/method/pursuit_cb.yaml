# Constant bearing (brief §6): every pursuer holds the line-of-sight bearing to the evader.
name: pursuit_cb
profile: pursuit
