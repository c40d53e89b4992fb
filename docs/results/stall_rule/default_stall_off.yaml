controller:
  stall_decisions: 0
