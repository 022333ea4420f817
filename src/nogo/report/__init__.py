"""The reproduction of the paper: the pipeline that runs it and the renderer of its report."""
