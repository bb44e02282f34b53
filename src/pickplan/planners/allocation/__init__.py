"""Task allocation: the least makespan of two arms, proven over the allocations of the parts to the arms."""
