# memc compiler: being written
