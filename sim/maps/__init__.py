"""Maps: the grid every reader returns, the file formats of SPEC section 6, generators.

- :mod:`~sim.maps.grid`: :class:`GridMap`, :class:`Scenario`, :class:`MapError`, points;
- :mod:`~sim.maps.readers`: MovingAI ``.map``/``.scen``, ROS map_server YAML, images, text;
- :mod:`~sim.maps.generators`: mazes, random obstacles, rooms, corridors, empty rooms;
- :mod:`~sim.maps.window`: conservative resampling, cropping to what the goals reach, and the
  :class:`Window` that keeps the planned grid in the original map's cells and metres.
"""

from sim.maps.grid import (GridMap, MapError, Scenario, file_error, parse_point,
                           parse_world_point)
from sim.maps.readers import (load_map, read_image_map, read_movingai_map, read_ros_map,
                              read_scen, read_text_map, write_text_map)
from sim.maps.window import Window, coarsen, crop, reachable, scale_for_cell

__all__ = ["GridMap", "MapError", "Scenario", "file_error", "parse_point", "parse_world_point",
           "load_map", "read_image_map", "read_movingai_map", "read_ros_map", "read_scen",
           "read_text_map", "write_text_map", "Window", "coarsen", "crop", "reachable",
           "scale_for_cell"]
