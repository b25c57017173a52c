"""Memory sharing between DQN agents in a grid world: the environment of the thesis that asks
whether DQN agents with prioritised experience replay learn faster when they send each other
replay memories chosen by TD-error priority (four agents in an 8 × 8 grid world, one
transition sent a step; the text we have names no author, title or year).

* :mod:`.layout`: the map, the moves and the goal cells (plain numpy);
* :mod:`.world`: the grid world as pure JAX functions (:class:`WorldConfig`, :class:`World`);
* :mod:`.reference`: the same rules in pure Python/numpy (:class:`ReferenceWorld`);
* :mod:`.messages`: the message shuffle (:func:`shuffle_messages`);
* :mod:`.replay`: the replay memory, a ring of 50 transitions with proportional priorities;
* :mod:`.dqn`: the network, the double-DQN TD error, one optax update, ε-greedy;
* :mod:`.agents`: :class:`AgentConfig`, the five agent types (:data:`AGENT_TYPES`: PS-None,
  PS-US, PS-PS, PS-PUS, PUS-PS) and an agent's step (:class:`Agent`);
* :mod:`.training`: runs of the world, its agents and the messages, ``lax.scan`` over steps and
  ``vmap`` over runs (:class:`RunConfig`, :class:`Trainer`), the thesis's measures and
  :func:`measure_throughput`;
* :mod:`.study`: the thesis's study into the run store, resumable, on pinned workers
  (``evoforage sharing study``), and the layout bench (``learner_bench``);
* :mod:`.results`: the study read back: its table, the thesis's findings checked, its figures
  (``evoforage sharing table`` / ``plot``; no JAX);
* :mod:`.gpcompare`: GP against the DQN types at equal steps and equal wall time
  (``evoforage sharing gp-compare``);
* :mod:`.problem` and :mod:`.plugin`: GP-evolved moves for the same agents on the same tasks
  (``evoforage evolve --problem sharing``; the primitive set is ``primitives/sharing.py``).

JAX is an optional extra (``pip install evoforage[sharing]``); nothing else in evoforage imports
this package (the plugin registry finds the plugin by its entry point, and the plugin imports
JAX only when an experiment runs).
"""
