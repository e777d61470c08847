"""Scenes: what is around the robot in an episode, who is to be greeted, and how scenes are drawn.

``people`` (people, sounds, obstacles, a person's figure), ``walking``,
``projection`` (onto the panorama), ``scene`` (the Scene and the who-to-greet
rule), ``paper`` (the paper's five scenarios and the project's sampler),
``literal`` (the paper's rules drawn literally), ``crowds`` (random lobby-like
scenes), ``dicts`` and ``scene_files`` (scenes from plain data and TOML files),
``source`` (where a world's reset gets its scene) and ``cases`` (the rows of
an evaluation and each episode's seed).
"""
