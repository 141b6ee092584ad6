# #32: a second stage of the generalist (models/configs/general-separate.yaml), resumed from it with --resume: the
# same random networks and mixed fleets, with the entropy bonus that kept the paper consecutive model's I and T
# moving (models/configs/ent-paper-cells.yaml). Everything else comes from the resumed run.
ent_coef: 0.005
