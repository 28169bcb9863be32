"""``dermis view``: an interactive window on the same renderer as ``dermis render``.

The Viewer (app.py) owns one :class:`dermis.render.renderer.Renderer` made with the window's
context, re-renders only when something changed, and draws a Dear ImGui panel generated
from the parameter table (panel.py). camera.py is the orbit and light-direction math,
hot_reload.py watches the shader folder. Needs the optional extra ``dermis[viewer]``.
"""
