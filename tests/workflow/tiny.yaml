# workflow/Snakefile on the tiny case (tests/workflow/test_workflow.sh): 2 windows of 2 members,
# and a sweep of friction with 2 values of 1 window each.
case: tests/cases/tiny.ini
windows: 2
members: 2
seed_base: 1
member_window_revolutions: null
threads: 1
out: results/tiny
sweep:
  key: contact.friction
  values: [0.3, 0.5]
  start: fork
  from_step: 1
  windows: 1
