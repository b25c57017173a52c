"""Memory sharing between DQN agents in a grid world: the environment of the thesis that asks
whether DQN agents with prioritised experience replay learn faster when they send each other
replay memories chosen by TD-error priority (four agents in an 8 × 8 grid world, one
transition sent a step; its author, title and year are still to be filled in here).

* :mod:`.layout`: the map, the moves and the goal cells (plain numpy);
* :mod:`.world`: the grid world as pure JAX functions (:class:`WorldConfig`, :class:`World`);
* :mod:`.reference`: the same rules in pure Python/numpy (:class:`ReferenceWorld`);
* :mod:`.messages`: the message shuffle (:func:`shuffle_messages`);
* :mod:`.problem` and :mod:`.plugin`: GP-evolved moves for the same agents on the same tasks
  (``evoforage evolve --problem sharing``; the primitive set is ``primitives/sharing.py``).

JAX is an optional extra (``pip install evoforage[sharing]``); nothing else in evoforage imports
this package (the plugin registry finds the plugin by its entry point, and the plugin imports
JAX only when an experiment runs).
"""
