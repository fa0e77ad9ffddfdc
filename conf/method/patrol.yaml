# Reference policy (issue 11): never engage. The whole team patrols to the treasure whatever it
# senses. In a world that rewards decisions it must not win as a rule. Every domain.
name: patrol
profile: any
