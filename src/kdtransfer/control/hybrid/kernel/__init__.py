"""The compiled tick kernel of the hybrid controller: its graph, its inputs and its binding."""
