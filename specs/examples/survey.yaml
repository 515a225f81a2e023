# Four yes/no answers from people of two groups that nobody recorded: the group H is latent, learned by EM.
#   bprog learn specs/examples/survey.yaml --data specs/examples/data/survey.csv --missing em --restarts 3 --seed 1
program: survey
variables:
  H: [g1, g2]
  Q1: [no, yes]
  Q2: [no, yes]
  Q3: [no, yes]
  Q4: [no, yes]
decomposition: [P(H), P(Q1 | H), P(Q2 | H), P(Q3 | H), P(Q4 | H)]
forms:
  P(H): {learn: {form: table}}
  P(Q1 | H): {learn: {form: table}}
  P(Q2 | H): {learn: {form: table}}
  P(Q3 | H): {learn: {form: table}}
  P(Q4 | H): {learn: {form: table}}
learn: {latent: [H]}
