"""maze/vision: the old name of the perception layer still imports the very same objects."""

from __future__ import annotations

import subprocess
import sys


def test_old_imports_give_the_vision_package_s_objects():
    import maze.vision
    import vision
    import vision.reference
    import vision.tracking
    from maze.vision import BoardNotFound, map_from_image
    from maze.vision.reference import find_markers
    from maze.vision.tracking import board_pose

    assert map_from_image is vision.map_from_image and BoardNotFound is vision.BoardNotFound
    assert maze.vision.map_from_file is vision.map_from_file
    assert find_markers is vision.reference.find_markers
    assert board_pose is vision.tracking.board_pose
    assert maze.vision.mapping is sys.modules["vision.mapping"]


def test_the_world_does_not_import_perception():
    code = ("import sys, maze, maze.env, maze.board, maze.camera, maze.suite; "
            "print(any(m == 'vision' or m.startswith('vision.') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
