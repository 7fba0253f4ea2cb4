"""Historical markings: innovation numbers for connection genes and ids for new hidden nodes.

As in Stanley's NEAT, the same structural mutation made more than once within one generation
gets the same markings, so crossover and speciation see it as the same gene. Across
generations the tables are cleared and a repeat mutation is a new innovation.
"""
from __future__ import annotations


class InnovationTracker:
    def __init__(self, num_inputs: int, num_outputs: int):
        # Innovations 0 .. n_in*n_out-1 are the input->output connections of the initial
        # topology, numbered in a fixed order so every initial genome agrees on them.
        self._initial = {(src, dst): i * num_outputs + dst
                         for i, src in enumerate(range(-1, -num_inputs - 1, -1))
                         for dst in range(num_outputs)}
        self.next_innovation = num_inputs * num_outputs
        self.next_node_id = num_outputs
        self._connections: dict[tuple[int, int], int] = {}
        self._splits: dict[int, tuple[int, int, int]] = {}

    def new_generation(self) -> None:
        self._connections.clear()
        self._splits.clear()

    def initial_connection(self, src: int, dst: int) -> int:
        return self._initial[(src, dst)]

    def connection(self, src: int, dst: int) -> int:
        """Innovation number of a new connection src->dst made this generation."""
        key = (src, dst)
        if key not in self._connections:
            self._connections[key] = self.next_innovation
            self.next_innovation += 1
        return self._connections[key]

    def split(self, innovation: int) -> tuple[int, int, int]:
        """(new node id, innovation of src->node, innovation of node->dst) for splitting the
        connection with this innovation number this generation."""
        if innovation not in self._splits:
            self._splits[innovation] = (self.next_node_id, self.next_innovation,
                                        self.next_innovation + 1)
            self.next_node_id += 1
            self.next_innovation += 2
        return self._splits[innovation]

    # ----------------------------------------------------------------------- checkpointing
    def state_dict(self) -> dict:
        return {
            "next_innovation": self.next_innovation,
            "next_node_id": self.next_node_id,
            "connections": [[s, d, i] for (s, d), i in self._connections.items()],
            "splits": [[k, *v] for k, v in self._splits.items()],
        }

    def load_state_dict(self, state: dict) -> None:
        self.next_innovation = int(state["next_innovation"])
        self.next_node_id = int(state["next_node_id"])
        self._connections = {(int(s), int(d)): int(i) for s, d, i in state["connections"]}
        self._splits = {int(k): (int(a), int(b), int(c)) for k, a, b, c in state["splits"]}
