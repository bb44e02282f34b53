"""Task allocation: the least makespan of two arms, proven over the divisions of the parts."""
