# The superposition of the Koala proximity map and the light map (docs/operators.md): location Dir Prox LightDir,
# perception Px0..Px15 Amb0..Amb15, the shared action Rot. Both sub-maps declare `learn` terms, so this spec
# refers to the maps as `koala reproduce` learns them (OUT/learned/); koala.experiment.hierarchy builds the same
# superposition in memory with bprog.superpose and saves it to OUT/learned/superposition.yaml.
# The maps are in the folder above: koala allows specs/koala; bprog needs --allow-path specs/koala (docs/security.md).
program: koala_proximity_light
compose:
  superposition: [../proximity_map.yaml, ../light_map.yaml]
