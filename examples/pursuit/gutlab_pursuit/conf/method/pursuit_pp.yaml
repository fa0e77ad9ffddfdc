# Pure pursuit (brief §6): every pursuer heads straight at the evader.
name: pursuit_pp
profile: pursuit
