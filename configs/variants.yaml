# Method variants: `magrid compare --methods safety-sac,safety-sac+guided` trains `<method>+<variant>` as
# `<method>` with these config overrides (dotted paths as in --set; a --set of the same path wins).
# Without a variant a method is the paper's, unchanged.
#
# guided: exploration that does not wreck the grid and an expert that teaches (docs/methods.md):
#   before learning_starts a decision proposes keep, the fast greedy expert's choice, or one of the DC
#   screen's top configurations (never a uniform draw over everything); afterwards the expert's choice
#   now and then; the actor also imitates the expert's transitions (behaviour cloning, weight 1).
guided:
  explore.mode: guided
  sac.bc_weight: 1.0

# teacher: guided, and the run starts from the compare's teacher data (`magrid compare --teacher DIR`,
#   made by `magrid teach`): the buffer pre-filled with the expert's transitions and
#   teacher.pretrain_updates gradient updates on them before the first grid step, where the actor
#   imitates the expert through the encoder (teacher.actor: imitate); every later update clones the
#   batch's expert transitions through the encoder too (sac.imitate), so SAC's actor step on a critic
#   that ranks the expert's own choice first almost never does not wash the imitation out
#   (scripts/decision_agreement.py, ieee36, one seed, 40 teacher episodes: the actor's first choice
#   is the expert's on 48 % of held-apart expert states after 10,000 steps with it, 18 % without).
teacher:
  explore.mode: guided
  sac.bc_weight: 1.0
  sac.imitate: true
  teacher.path: $TEACHER

# hard: harder training episodes (curriculum.*): half start a few steps before doing nothing reaches
#   the danger threshold, and a third of the episodes after a failure replay a failed one (SMAAC's
#   chronic priority), so more of the budget is decisions.
hard:
  curriculum.danger_starts: 0.5
  curriculum.lead: 6
  curriculum.priority: 0.3

# forecast: the encoder also learns every line's loading one step after doing nothing (sac.forecast,
#   its own optimiser step, taught by keep's simulation at each decision and by the teacher data's
#   keep_rho), so the pure policy can act only where keep would overload without simulating
#   (`magrid compare --act-forecast 1.0`: the runs of this variant act on it, the others as they are).
forecast:
  sac.forecast: true

# unmasked: the action space before no-op masking (2026-12-14): a configuration equal to a substation's
#   current topology may be proposed and runs, changing nothing but spending the substation's cooldown
#   (noop_configs: allow).  An ablation of the masking (docs/results/noop-ieee36/), not a recipe.
unmasked:
  noop_configs: allow

# noop-keep: such a configuration may be proposed, as unmasked, but is mapped to keep: nothing reaches
#   Grid2Op and no cooldown is spent (noop_configs: keep; issue 12 item 4's "or mapped to keep").  The
#   actors' probability of it acts as probability of keep.  An ablation (docs/results/noop-ieee36/).
noop-keep:
  noop_configs: keep

# loading: a loading critic (sac.loading_critic): a third central critic learns, through the shared
#   encoder, how much each joint action changes the max loading one step ahead against keep, from the
#   compare's teacher data made with `magrid teach --all-candidates` (teacher.loading_epochs passes
#   first, then a step after every update); the runs then act by it (eval.gate: loading): in danger
#   each agent proposes the configuration it ranks first and the coordinator runs the best where its
#   predicted drop beats keep by gate_margin.  No simulation at decision (docs/results/loading-critic/).
#   Its own step at 1e-3 (sac.lr_loading, the other critics' 3e-4 before 2026-12-25): chosen on training
#   episodes of ieee36 and ieee36-neurips (docs/results/loading-lr/) and, once safe mode's reconnection
#   was checked, of ieee118 (docs/results/reconnect-check/); still a choice to make on a new grid's
#   training episodes (--set sac.lr_loading=3e-4), not a constant.
loading:
  sac.loading_critic: true
  sac.lr_loading: 1.0e-3
  eval.gate: loading
