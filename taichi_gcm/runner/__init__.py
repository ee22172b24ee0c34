"""The lab-test runner: a request becomes a scene (``scene``), the scene is stepped through its
test's protocol (``driver``, ``run``), and the result is assembled (``result``) and written to
its run directory; ``request`` checks and resolves a user's request, ``batch`` steps many scenes
together, ``progress`` reports on the way.
"""
