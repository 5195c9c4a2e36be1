" .mem files are memc specs (docs/language.md)
autocmd BufRead,BufNewFile *.mem setfiletype mem
