# A program whose terms are questions to the obstacle map: its P(IrL) P(Obs | IrL) is the map's P(IrL Obs).
variables:
  Obs: [near, far]
  IrL: [low, high]
decomposition: [P(IrL), P(Obs | IrL)]
forms:
  P(IrL): {question: {spec: obstacle.yaml, ask: "P(IrL)"}}
  P(Obs | IrL): {question: {spec: obstacle.yaml, ask: "P(Obs | IrL)"}}
