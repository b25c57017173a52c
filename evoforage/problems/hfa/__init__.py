"""Hierarchical finite-state automata (HiTAB; Luke & Ziparo 2010) controlling the robots of
the foraging world: the automaton model and its YAML files (:mod:`.automaton`), the features
a morphology gives (:mod:`.features`), the reference semantics (:mod:`.controller`), evolved
transition rules (:mod:`.problem`, :mod:`.plugin`) and the ``evoforage hfa`` commands
(:mod:`.cli`)."""
