// Being written: see core/include/core/image.h
