# city-stage1.yaml with mixed aircraft types: paper 0.8, light 0.2 (each aircraft draws its type at its spawn).
base: city-stage1.yaml
env:
  aircraft_mix: {paper: 0.8, light: 0.2}
