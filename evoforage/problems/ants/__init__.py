"""Pheromone foraging on a grid: MASON's ``antsforage`` demo (Panait & Luke, AAMAS 2004 /
ALife 2004), exact to its rules, compiled with numba, with a pure-Python reference.

* :mod:`.config`: the task (:class:`AntsTask`, :func:`load_task`), YAML with file:line errors;
* :mod:`.world`: the compiled world (:class:`AntWorld`);
* :mod:`.reference`: the same rules in pure Python (:class:`ReferenceWorld`);
* :mod:`.simulate`: :func:`simulate` over seeds and :func:`bench`;
* :mod:`.render`: PNG / GIF of the grids and the delivery-curve plot;
* :mod:`.problem`: evolving the ants' move (``evoforage evolve --problem ants``), one tree of
  ``primitives/ants.py`` for all ants, fitness the food delivered;
* :mod:`.cli`: ``evoforage ants simulate`` (``register(subparsers)``), which runs a tree too.
"""
