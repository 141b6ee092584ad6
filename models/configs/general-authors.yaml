# #32: one policy for any corridor network, in the authors' whole setting (env.setting: authors-code): the
# recipe of models/configs/general.yaml (the sequencer cloned, DAgger, value fit, PPO with a decaying imitation
# term, the gap reward terms, the local critic, target_kl 0.02) on the random networks of `--scenario random`,
# drawn for the authors' aircraft, with mixed fleets of 3, 5 and 10 aircraft.
base: general.yaml
env:
  setting: authors-code
