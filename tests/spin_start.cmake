# Copies the plan folder SRC to DST with the scenario's start rate in plan.json set to
# 0.01 rad/s about x, so that the plan no longer starts at the scenario's start state.
file(REMOVE_RECURSE ${DST})
file(COPY ${SRC}/ DESTINATION ${DST})
file(READ ${DST}/plan.json plan)
string(JSON plan SET "${plan}" scenario start angular_velocity 0 "0.01")
file(WRITE ${DST}/plan.json "${plan}")
