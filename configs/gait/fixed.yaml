# @package _global_
# The paper's gait, the default: every step at its fixed time (wpg.gait: first_ds 0.3 s, single_support 0.7 s,
# double_support 0.1 s) in its fixed order. Every recorded episode and figure runs it.
wpg:
  gait:
    adapt: false
