# ctde-stage1-route.yaml with the authors' aircraft.
base: ctde-stage1-route.yaml
env: {aircraft: authors-code}
