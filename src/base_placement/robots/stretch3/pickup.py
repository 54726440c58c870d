def pickup(*a, **k):
    raise NotImplementedError
