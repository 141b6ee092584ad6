# A resumed stage of the generalist: an entropy bonus.
ent_coef: 0.005
