"""Audits of the benchmark's validity, each a command that prints its table and exits non-zero on a violation:

python -m csot_bench.audit.tasks     # success predicates against adversarial end states
python -m csot_bench.audit.factors   # held-out factor values are unseen (margins, image and shape distances) and visible
python -m csot_bench.audit.layouts   # start layouts of the relation tasks do not give the instructed relation away
python -m csot_bench.audit.cross_success  # how often one task's expert meets another's instruction (blind chance levels)
"""
