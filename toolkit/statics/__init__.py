"""The machinery of :func:`toolkit.allocate_force`: the effort rows it keeps (:mod:`.rows`), the
compiled statics and exact nearest force (:mod:`.compiled`), and the Python-side QPs
(:mod:`.python_side`)."""
