"""The benchmark, one module a job, the walk one way: :mod:`.benchmark` (the command line ``evaluate.py`` runs) ->
:mod:`.analyses` (the rules chosen on the agent's data, paired differences, verdict, headroom, fill oracle) ->
:mod:`.play` (policies on a plan of episodes, through :mod:`policies.rollout`) -> :mod:`.baselines` (the catalogue
of rules) and :mod:`.report` (each policy's row, the markdown, the files written) -> :mod:`.plots`; every interval
is :mod:`nico_shake_env.stats`'."""
