# One round of an adaptive study: the runs it adds (length m, contrast mu_SS/mu_LL, seed) and
# why. Edit it before the round runs (add, remove or change runs); stop: says why the study
# ends here. Written by the planner (bandsim.study.adaptive.plan_round).
round: 2
spent:
  core_hours: 5.723216274074073
budget:
  core_hours: 6.0
called:
- - 0.2
  - 0.25
- - 0.4
  - 0.25
- - 0.4
  - 0.5
- - 0.4
  - 0.707
runs: []
left_out: 10
stop:
  reason: budget
  text: 'stopped before round 2: the budget cannot take the next planned run (spent 5.723 of 6 core_hours; 10 planned
    runs left out)'
