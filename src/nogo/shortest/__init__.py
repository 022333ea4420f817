"""The free vehicle's shortest-path geometry, below the planners and the vehicle: routes of straight legs and
circular arcs (:mod:`~nogo.shortest.routes`), the tangent visibility graph (:mod:`~nogo.shortest.visibility`),
its start-free part solved once per goal and zones (:mod:`~nogo.shortest.goal_graph`), and the heading of
the first leg of the shortest path from any start (:func:`~nogo.shortest.goal_graph.first_leg_headings`,
what ``start_heading = "auto"`` means). Numpy only; the planners build on it."""
