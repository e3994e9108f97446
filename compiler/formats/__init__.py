"""Model formats: the readers (:mod:`.native` YAML/JSON, :mod:`.drn` Storm's explicit format,
:mod:`.cassandra` ``.pomdp``, :mod:`.prism` through stormpy) and the writers (:mod:`.writers`).
Every reader reports a malformed file with its name and line (:class:`~pomsat.compiler.errors.ModelError`)."""
