# split, setting paper: consecutive's recipe.
base: consecutive.yaml
