" sdfc scene scripts: *.sdf (docs/language.md)
autocmd BufRead,BufNewFile *.sdf setfiletype sdf
